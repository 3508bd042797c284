//! The figures: particle snapshots (Figs. 6, 8), probe pressure histories (Figs. 7, 9), the
//! leading edge (Fig. 10) and the POV-Ray renders of the free surface (Fig. 11), with the CSV
//! files of the histories.

use std::path::{Path, PathBuf};

use super::{Outcome, PaperOptions, PaperStudy, Variant, NOISE_WINDOW};
use crate::case::Case;
use crate::model::weight::Weight;
use crate::output::{Frame, Pvd, DUMMY, FLUID, PVD_FILE};
use crate::study::history::{grid, quantile, Signal};
use crate::study::plot::{
    draw_line_plots, draw_particles, draw_stacked_plots, LinePlot, ParticlePlot, Series, Style,
};
use crate::study::validation::MARTIN_MOYCE;
use crate::study::{create_dir, csv_number, on_path, read_frame, write_text, StudyError};
use crate::surface::{render_povray, surface_stem, write_frame_surface, FrameSurface};

/// The times of the particle snapshots (the paper's Figs. 6 and 8), s.
pub const SNAPSHOT_TIMES: [f64; 2] = [0.25, 0.5];
/// Spacing of the resampled histories in `pressure_histories.csv` and `front.csv`, s.
pub const CSV_INTERVAL: f64 = 0.001;

/// The [`SNAPSHOT_TIMES`] a run to `end_time` reaches.
pub fn snapshot_times(end_time: f64) -> Vec<f64> {
    SNAPSHOT_TIMES
        .into_iter()
        .filter(|&t| t <= end_time + 1e-9)
        .collect()
}

/// A free-surface render (the paper's Fig. 11).
#[derive(Debug, Clone)]
pub struct Render {
    /// Simulated time of the frame, s.
    pub time: f64,
    /// The PNG.
    pub png: PathBuf,
}

impl PaperStudy {
    /// Figs. 6 and 8: per variant and time, the particles coloured by pressure on one scale
    /// ([`colour_scale`]). Returns the scale and per variant the (time, PNG) pairs drawn.
    #[allow(clippy::type_complexity)]
    pub(super) fn write_snapshots(
        &self,
        fig: &Path,
    ) -> Result<(f64, Vec<(Variant, Vec<(f64, PathBuf)>)>), StudyError> {
        let g = &self.case.geometry;
        let l0 = self.case.numerics.l0;
        let layers = (g.wall_layers + g.dummy_layers) as f64 * l0;
        let extent = (
            (-layers - l0, g.tank[0] + layers + l0),
            (-layers - l0, g.tank[1] + l0),
        );
        // Every frame first: the scale is common to all of them.
        let mut frames = Vec::new();
        for o in &self.outcomes {
            for (t, frame) in frames_near(&o.dir, &self.snapshot_times())? {
                frames.push((o.variant, t, frame));
            }
        }
        let fluid: Vec<f64> = frames
            .iter()
            .flat_map(|(_, _, f)| {
                f.pressure
                    .iter()
                    .zip(&f.particle_type)
                    .filter(|(_, &k)| k == FLUID)
                    .map(|(&p, _)| p)
            })
            .collect();
        let top = colour_scale(fluid);
        let mut out: Vec<(Variant, Vec<(f64, PathBuf)>)> = self
            .outcomes
            .iter()
            .map(|o| (o.variant, Vec::new()))
            .collect();
        for (v, t, frame) in &frames {
            let x: Vec<f64> = frame.positions.iter().map(|p| p[0]).collect();
            let y: Vec<f64> = frame.positions.iter().map(|p| p[1]).collect();
            let value: Vec<f64> = frame
                .pressure
                .iter()
                .zip(&frame.particle_type)
                .map(|(&p, &k)| if k == DUMMY { f64::NAN } else { p })
                .collect();
            let path = fig.join(format!("snapshot_{}_t{t:.2}.png", v.slug()));
            draw_particles(
                &path,
                &ParticlePlot {
                    title: format!("{}: t = {:.3} s", v.label(), frame.time),
                    x: &x,
                    y: &y,
                    value: &value,
                    range: (0.0, top),
                    bar_label: "p (Pa)".into(),
                    extent,
                    diameter: l0,
                },
                self.width,
                self.height,
            )?;
            if let Some((_, list)) = out.iter_mut().find(|(w, _)| w == v) {
                list.push((*t, path));
            }
        }
        Ok((top, out))
    }

    /// The probes' names, from the first outcome that has them.
    pub(super) fn probe_names(&self) -> Vec<String> {
        self.outcomes
            .iter()
            .find(|o| !o.probes.is_empty())
            .map(|o| o.probes.iter().map(|(n, _)| n.clone()).collect())
            .unwrap_or_default()
    }

    /// Figs. 7 and 9: per variant the probes side by side; an overlay of the six per probe;
    /// `pressure_histories.csv` on a common grid.
    pub(super) fn write_pressure(
        &self,
        dir: &Path,
        fig: &Path,
    ) -> Result<Vec<PathBuf>, StudyError> {
        let mut files = Vec::new();
        let names = self.probe_names();
        let end = self.case.run.end_time;
        let panel = |title: String, series: Vec<Series>, y_range: (f64, f64)| LinePlot {
            title,
            x_label: "t (s)".into(),
            y_label: "p (Pa)".into(),
            x_range: Some((0.0, end)),
            y_range: Some(y_range),
            series,
            ..LinePlot::default()
        };
        // One vertical scale per probe for all six, set by the bulk of the samples: the
        // highest spikes (a step or two at the impact) are cut off rather than squeezing the
        // rest flat.
        let raw_range: Vec<(f64, f64)> = (0..names.len())
            .map(|k| {
                let all: Vec<f64> = self
                    .outcomes
                    .iter()
                    .filter_map(|o| o.probes.get(k))
                    .flat_map(|(_, s)| s.v.iter().copied())
                    .collect();
                let lo = quantile(&all, 0.002).min(0.0);
                let hi = quantile(&all, 0.998).max(1.0);
                (lo - 0.05 * (hi - lo), hi * 1.05)
            })
            .collect();
        let smooth: Vec<Vec<Signal>> = self
            .outcomes
            .iter()
            .map(|o| {
                o.probes
                    .iter()
                    .map(|(_, s)| Signal {
                        t: s.t.clone(),
                        v: s.moving_average(NOISE_WINDOW),
                    })
                    .collect()
            })
            .collect();
        let window = format!("{:.0} ms moving average", NOISE_WINDOW * 1e3);
        for (o, smooth) in self.outcomes.iter().zip(&smooth) {
            if o.probes.is_empty() {
                continue;
            }
            let panels: Vec<LinePlot> = o
                .probes
                .iter()
                .zip(smooth)
                .enumerate()
                .map(|(k, ((name, s), m))| {
                    panel(
                        format!("{}: {name}", o.variant.label()),
                        vec![
                            Series {
                                label: "every step".into(),
                                points: s.points(),
                                style: Style::Line,
                                colour: o.variant.colour(),
                                faint: true,
                            },
                            Series {
                                label: window.clone(),
                                points: m.points(),
                                style: Style::Line,
                                colour: 6,
                                faint: false,
                            },
                        ],
                        raw_range[k],
                    )
                })
                .collect();
            let path = fig.join(format!("pressure_{}.png", o.variant.slug()));
            draw_stacked_plots(&path, &panels, self.width, self.height)?;
            files.push(path);
        }
        // The overlay of the six, averaged over the noise window: the raw signals on top of
        // each other would hide one another.
        let overlay: Vec<LinePlot> = names
            .iter()
            .enumerate()
            .map(|(k, name)| {
                let series: Vec<Series> = self
                    .outcomes
                    .iter()
                    .zip(&smooth)
                    .filter(|(_, m)| m.len() > k)
                    .map(|(o, m)| Series {
                        label: o.variant.label(),
                        points: m[k].points(),
                        style: Style::Line,
                        colour: o.variant.colour(),
                        faint: false,
                    })
                    .collect();
                let hi = series
                    .iter()
                    .flat_map(|s| s.points.iter().map(|p| p.1))
                    .fold(1.0, f64::max);
                let lo = series
                    .iter()
                    .flat_map(|s| s.points.iter().map(|p| p.1))
                    .fold(0.0, f64::min);
                panel(
                    format!("{name}: {window}"),
                    series,
                    (lo - 0.05 * (hi - lo), 1.05 * hi),
                )
            })
            .collect();
        if !overlay.is_empty() {
            let path = fig.join("pressure_overlay.png");
            draw_stacked_plots(&path, &overlay, self.width, self.height)?;
            files.push(path);
        }
        // The histories on one grid: a column per variant and probe.
        let mut header = vec!["time".to_string()];
        for o in &self.outcomes {
            for n in &names {
                header.push(format!("{}_{n}", o.variant.slug()));
            }
        }
        let mut csv = header.join(",") + "\n";
        for t in grid(end, CSV_INTERVAL) {
            let mut row = vec![format!("{t:.3}")];
            for o in &self.outcomes {
                for k in 0..names.len() {
                    row.push(csv_number(o.probes.get(k).and_then(|(_, s)| s.at(t))));
                }
            }
            csv += &(row.join(",") + "\n");
        }
        let path = dir.join("pressure_histories.csv");
        write_text(&path, &csv)?;
        files.push(path);
        Ok(files)
    }

    /// Fig. 10: Z against T for every variant over Martin & Moyce; `front.csv`.
    pub(super) fn write_front(&self, dir: &Path, fig: &Path) -> Result<Vec<PathBuf>, StudyError> {
        let mut series: Vec<Series> = self
            .outcomes
            .iter()
            .filter(|o| !o.front.is_empty())
            .map(|o| Series {
                label: o.variant.label(),
                points: o.front.clone(),
                style: Style::Line,
                colour: o.variant.colour(),
                faint: false,
            })
            .collect();
        series.push(Series {
            label: "Martin & Moyce (1952), n² = 2".into(),
            points: MARTIN_MOYCE.to_vec(),
            style: Style::Markers,
            colour: 6,
            faint: false,
        });
        let (_, t_scale) = crate::run::front_scales(&self.case);
        let plot = LinePlot {
            title: "Leading edge".into(),
            x_label: "T = t √(2g/a)".into(),
            y_label: "Z = z/a".into(),
            x_range: Some((0.0, t_scale * self.case.run.end_time)),
            series,
            ..LinePlot::default()
        };
        let png = fig.join("front.png");
        draw_line_plots(&png, &[plot], self.width, self.height)?;
        let mut csv = String::from("time,T");
        for o in &self.outcomes {
            csv += &format!(",Z_{}", o.variant.slug());
        }
        csv.push('\n');
        for t in grid(self.case.run.end_time, CSV_INTERVAL) {
            csv += &format!("{t:.3},{}", csv_number(Some(t_scale * t)));
            for o in &self.outcomes {
                csv += &format!(",{}", csv_number(o.front_t.at(t)));
            }
            csv.push('\n');
        }
        let path = dir.join("front.csv");
        write_text(&path, &csv)?;
        Ok(vec![png, path])
    }
}

/// The particle files of the run in `dir` nearest each of `times` (those within half a second
/// of a hundredth: frames fall a step or so after their output times), as (time asked, frame).
/// A run without particle files has none.
fn frames_near(dir: &Path, times: &[f64]) -> Result<Vec<(f64, Frame)>, StudyError> {
    let Ok(pvd) = Pvd::read(&dir.join(PVD_FILE)) else {
        return Ok(Vec::new());
    };
    let mut out = Vec::new();
    for &t in times {
        let Some(e) = pvd.nearest(t).map(|k| &pvd.entries()[k]) else {
            continue;
        };
        if (e.time - t).abs() > 0.005 {
            continue;
        }
        out.push((t, read_frame(dir, &e.file)?));
    }
    Ok(out)
}

/// The top of the snapshots' colour scale: the 95th percentile of the fluid pressures, rounded
/// up to two significant figures (so that a few impact spikes do not wash the scale out).
///
/// ```
/// use mps::study::paper::colour_scale;
/// let p: Vec<f64> = (0..=100).map(|i| i as f64 * 100.0).collect();
/// assert_eq!(colour_scale(p), 9500.0);
/// assert_eq!(colour_scale(vec![0.0; 10]), 1.0);
/// ```
pub fn colour_scale(pressures: Vec<f64>) -> f64 {
    let q = quantile(&pressures, 0.95);
    if q.is_nan() || q <= 0.0 {
        return 1.0;
    }
    let unit = 10f64.powf(q.log10().floor() - 1.0);
    (q / unit - 1e-9).ceil() * unit
}

/// The variant whose free surface Fig. 11 shows: the paper's present method.
const RENDERED: Variant = Variant {
    weight: Weight::Log,
    reduction: true,
};

/// Fig. 11 of the study: the free surface of [`RENDERED`]'s run at the render times it reaches,
/// into the study's `figures/`; none without POV-Ray (which `progress` is told).
pub(super) fn render_fig11(
    outcomes: &[Outcome],
    case: &Case,
    options: &PaperOptions,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<Vec<Render>, StudyError> {
    let settings = &options.settings;
    let fig = settings.dir.join("figures");
    create_dir(&fig)?;
    if !on_path("povray") {
        progress("povray is not installed: no renders of the free surface (Fig. 11)");
        return Ok(Vec::new());
    }
    let Some(o) = outcomes.iter().find(|o| o.variant == RENDERED) else {
        return Ok(Vec::new());
    };
    let times: Vec<f64> = options
        .render_times
        .iter()
        .copied()
        .filter(|&t| t <= o.simulated_time + 1e-9)
        .collect();
    let mut c = case.clone();
    o.variant.apply(&mut c);
    render_surfaces(o, &c, &times, settings.width, settings.height, &fig)
}

/// Fig. 11: the free surface of `outcome`'s frames nearest `times`, meshed and rendered with
/// POV-Ray into `dir` as `surface_t<T>.png` (the meshes and scenes go to the run's `surface/`).
pub fn render_surfaces(
    outcome: &Outcome,
    case: &Case,
    times: &[f64],
    width: u32,
    height: u32,
    dir: &Path,
) -> Result<Vec<Render>, StudyError> {
    let pvd = Pvd::read(&outcome.dir.join(PVD_FILE)).map_err(|source| StudyError::Record {
        path: outcome.dir.join(PVD_FILE),
        source,
    })?;
    let scenes = outcome.dir.join("surface");
    create_dir(&scenes)?;
    let opts = FrameSurface {
        width,
        height,
        ..FrameSurface::default()
    };
    let mut out = Vec::new();
    for &t in times {
        let Some(index) = pvd.nearest(t) else {
            continue;
        };
        let e = &pvd.entries()[index];
        let frame = read_frame(&outcome.dir, &e.file)?;
        if !frame.particle_type.contains(&FLUID) {
            continue;
        }
        write_frame_surface(case, &frame, &opts, &scenes, index)?;
        let png = dir.join(format!("surface_t{t:.2}.png"));
        render_povray(
            &scenes.join(format!("{}.pov", surface_stem(index))),
            &png,
            width,
            height,
        )?;
        out.push(Render { time: e.time, png });
    }
    Ok(out)
}
