//! The measures of a variant's run: the front's error against Martin & Moyce, the pressure
//! noise at the probes and the roughness of the pressure field.

use std::path::{Path, PathBuf};

use super::Variant;
use crate::output::{Frame, Pvd, RunStatus, FLUID, PVD_FILE, WALL};
use crate::study::history::{Signal, Table};
use crate::study::pressure;
use crate::study::validation::front_rms_error;
use crate::study::{read_frame, read_record, StudyError};

/// The window of the moving average the pressure noise is measured about, s.
pub const NOISE_WINDOW: f64 = 0.005;
/// The shift of the simulated T the front error is also reported with (the gate's release).
pub const FRONT_SHIFT: f64 = 0.175;
/// The front error is taken over Martin & Moyce's points up to this Z.
pub const FRONT_Z_MAX: f64 = 3.89;

/// What one variant's run left behind, and the measures the report gives.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The variant.
    pub variant: Variant,
    /// Its run folder.
    pub dir: PathBuf,
    /// How the run ended.
    pub status: RunStatus,
    /// The error of a failed run.
    pub error: Option<String>,
    /// Wall time of the run, s.
    pub wall_seconds: f64,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time reached, s.
    pub simulated_time: f64,
    /// The leading edge, (T, Z).
    pub front: Vec<(f64, f64)>,
    /// The leading edge Z against t (s).
    pub front_t: Signal,
    /// The probes: name and pressure (Pa) against t.
    pub probes: Vec<(String, Signal)>,
    /// Mean KSP iterations per step.
    pub ksp_mean: f64,
    /// Most KSP iterations of a step.
    pub ksp_max: f64,
    /// RMS error in Z against Martin & Moyce, as simulated and with T shifted by
    /// [`FRONT_SHIFT`]; `None` when the run does not reach far enough.
    pub front_rms: Option<f64>,
    /// See `front_rms`.
    pub front_rms_shifted: Option<f64>,
    /// Pressure noise at each probe ([`Signal::noise`] over [`NOISE_WINDOW`]), Pa.
    pub noise: Vec<f64>,
    /// Peak of each probe's pressure smoothed over [`NOISE_WINDOW`], Pa.
    pub peak: Vec<f64>,
    /// [`roughness`] of the pressure field, averaged over the particle files after t = 0, Pa.
    pub roughness: Option<f64>,
    /// The share of the interior fluid at p ≤ 0 in the particle files at 0.25 s and 0.5 s
    /// ([`crate::study::pressure::nonpositive_share`]).
    pub nonpositive: [Option<f64>; 2],
    /// The least, over the particle files, of the fluid's mean nearest-neighbour distance, in
    /// l0 ([`crate::study::pressure::mean_nearest_neighbour`]).
    pub nearest_min: Option<f64>,
    /// The hydrostatic error of the variant's run in still water ([`crate::case::Case::still_water`]),
    /// in the median particle file after 0.5 s and in the worst; `None` when that run failed.
    pub still_water: Option<[f64; 2]>,
}

/// The times of [`Outcome::nonpositive`], s.
pub const NONPOSITIVE_TIMES: [f64; 2] = [0.25, 0.5];

impl Outcome {
    /// Reads a variant's run folder (`run.json`, `steps.csv`, `probes.csv`, `front.csv`, and
    /// every particle file after t = 0 for the field's [`roughness`] at spacing `l0`).
    pub fn load(variant: Variant, dir: &Path, l0: f64) -> Result<Outcome, StudyError> {
        let record = read_record(dir)?;
        let steps = Table::read(&dir.join("steps.csv"))?;
        let its = steps.column("ksp_iterations")?;
        let probes_table = Table::read(&dir.join("probes.csv"))?;
        let t = probes_table.column("time")?;
        let probes = probes_table.header[1..]
            .iter()
            .map(|name| {
                Ok((
                    name.clone(),
                    Signal {
                        t: t.clone(),
                        v: probes_table.column(name)?,
                    },
                ))
            })
            .collect::<Result<Vec<_>, StudyError>>()?;
        let front_table = Table::read(&dir.join("front.csv"))?;
        let (ft, fz) = (front_table.column("T")?, front_table.column("Z")?);
        let front: Vec<(f64, f64)> = ft.iter().copied().zip(fz.iter().copied()).collect();
        let front_t = Signal {
            t: front_table.column("time")?,
            v: fz,
        };
        let mut rough = Vec::new();
        let mut nonpositive = [None; 2];
        let mut nearest_min: Option<f64> = None;
        if let Ok(pvd) = Pvd::read(&dir.join(PVD_FILE)) {
            for e in pvd.entries().iter().filter(|e| e.time > 0.0) {
                let frame = read_frame(dir, &e.file)?;
                rough.extend(roughness(&frame, l0));
                if let Some(nn) = pressure::mean_nearest_neighbour(&frame, l0) {
                    nearest_min = Some(nearest_min.map_or(nn, |m| m.min(nn)));
                }
                for (k, t) in NONPOSITIVE_TIMES.iter().enumerate() {
                    let here = pvd
                        .nearest(*t)
                        .is_some_and(|i| pvd.entries()[i].file == e.file);
                    if here && (e.time - t).abs() <= 0.01 {
                        nonpositive[k] = pressure::nonpositive_share(&frame);
                    }
                }
            }
        }
        Ok(Outcome {
            nonpositive,
            nearest_min,
            still_water: None,
            roughness: (!rough.is_empty()).then(|| rough.iter().sum::<f64>() / rough.len() as f64),
            variant,
            dir: dir.into(),
            status: record.status,
            error: record.error,
            wall_seconds: record.wall_seconds,
            steps: record.steps,
            simulated_time: record.simulated_time,
            front_rms: front_rms_error(&front, 0.0, FRONT_Z_MAX),
            front_rms_shifted: front_rms_error(&front, FRONT_SHIFT, FRONT_Z_MAX),
            front,
            front_t,
            noise: probes.iter().map(|(_, s)| s.noise(NOISE_WINDOW)).collect(),
            peak: probes
                .iter()
                .map(|(_, s)| s.smoothed_peak(NOISE_WINDOW))
                .collect(),
            probes,
            ksp_mean: its.iter().sum::<f64>() / its.len().max(1) as f64,
            ksp_max: its.iter().copied().fold(0.0, f64::max),
        })
    }

    /// A variant whose run left nothing readable (it failed to start): `why` says what happened.
    pub fn failed(variant: Variant, dir: &Path, why: String) -> Outcome {
        Outcome {
            variant,
            dir: dir.into(),
            status: RunStatus::Failed,
            error: Some(why),
            wall_seconds: f64::NAN,
            steps: 0,
            simulated_time: 0.0,
            front: Vec::new(),
            front_t: Signal::default(),
            probes: Vec::new(),
            ksp_mean: f64::NAN,
            ksp_max: f64::NAN,
            front_rms: None,
            front_rms_shifted: None,
            noise: Vec::new(),
            peak: Vec::new(),
            roughness: None,
            nonpositive: [None; 2],
            nearest_min: None,
            still_water: None,
        }
    }

    /// Mean noise over the probes.
    pub(super) fn mean_noise(&self) -> Option<f64> {
        let n: Vec<f64> = self
            .noise
            .iter()
            .copied()
            .filter(|x| x.is_finite())
            .collect();
        (!n.is_empty()).then(|| n.iter().sum::<f64>() / n.len() as f64)
    }
}

/// The roughness of a pressure field: the RMS, over the fluid particles inside the fluid (not
/// flagged free surface), of the difference between a particle's pressure and the mean
/// pressure of its fluid and wall neighbours closer than 2.1 l0, Pa. A smooth field scores
/// nearly zero (the mean of a linear field over a symmetric neighbourhood is its centre
/// value); particle-to-particle scatter, the irregular pressure of the paper's Figs. 6 and 8,
/// scores its size. `None` without interior fluid particles.
///
/// ```
/// use mps::output::{Frame, FLUID};
/// use mps::study::paper::roughness;
/// let l0 = 0.01;
/// let mut f = Frame::default();
/// for i in 0..20 {
///     for j in 0..20 {
///         let y = j as f64 * l0;
///         f.positions.push([i as f64 * l0, y, 0.0]);
///         f.pressure.push(1000.0 * 9.81 * (0.2 - y));
///         f.particle_type.push(FLUID);
///         f.free_surface.push(i32::from(i < 2 || i > 17 || j < 2 || j > 17));
///     }
/// }
/// // Hydrostatic: smooth.
/// assert!(roughness(&f, l0).unwrap() < 1e-9);
/// // A checkerboard of ±100 Pa on top of it: of the 12 neighbours within 2.1 l0, the 4 nearest
/// // are of the other sign and 8 of the same, so each particle is 100 (1 − 4/12) Pa off.
/// for (k, p) in f.pressure.iter_mut().enumerate() {
///     *p += if (k + k / 20) % 2 == 0 { 100.0 } else { -100.0 };
/// }
/// let r = roughness(&f, l0).unwrap();
/// assert!((r - 200.0 / 3.0).abs() < 1e-6, "{r}");
/// ```
pub fn roughness(frame: &Frame, l0: f64) -> Option<f64> {
    let reach = 2.1 * l0;
    let cell = |p: &[f64; 3]| ((p[0] / reach).floor() as i64, (p[1] / reach).floor() as i64);
    let mut grid: std::collections::HashMap<(i64, i64), Vec<usize>> = Default::default();
    for (k, p) in frame.positions.iter().enumerate() {
        if frame.particle_type[k] == FLUID || frame.particle_type[k] == WALL {
            grid.entry(cell(p)).or_default().push(k);
        }
    }
    let (mut sum, mut n) = (0.0, 0usize);
    for (i, p) in frame.positions.iter().enumerate() {
        if frame.particle_type[i] != FLUID || frame.free_surface[i] != 0 {
            continue;
        }
        let (cx, cy) = cell(p);
        let (mut mean, mut m) = (0.0, 0usize);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for &j in grid.get(&(cx + dx, cy + dy)).map_or(&[][..], Vec::as_slice) {
                    let q = &frame.positions[j];
                    let r2 = (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) + (q[2] - p[2]).powi(2);
                    if j != i && r2 < reach * reach {
                        mean += frame.pressure[j];
                        m += 1;
                    }
                }
            }
        }
        if m > 0 {
            sum += (frame.pressure[i] - mean / m as f64).powi(2);
            n += 1;
        }
    }
    (n > 0).then(|| (sum / n as f64).sqrt())
}
