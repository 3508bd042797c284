//! Figures for the studies: line plots (linear or log–log axes, several panels side by side) and
//! particle snapshots coloured by a field with a colour bar, drawn by plotters into a pixel
//! buffer and written as PNG. Nothing outside Rust is needed: the text font (DejaVu Sans, from
//! the `dejavu` crate) is compiled in, so the figures look the same on every machine.
//!
//! Files are written atomically (temporary name, then rename), like every other result.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;

use crate::output::{write_atomic_bytes, OutputError};

/// Why a figure could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Drawing failed (plotters' message).
    #[error("drawing {path}: {message}")]
    Draw {
        /// The figure.
        path: PathBuf,
        /// What plotters said.
        message: String,
    },
    /// A figure has nothing to draw or a size of zero.
    #[error("{path}: {what}")]
    Empty {
        /// The figure.
        path: PathBuf,
        /// What is missing.
        what: String,
    },
    /// The PNG could not be encoded or written.
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// The font family every figure uses.
const FONT: &str = "sans-serif";

fn register_font() {
    static ONCE: OnceLock<()> = OnceLock::new();
    ONCE.get_or_init(|| {
        // A font compiled in is valid: a failure here is a broken build, not bad input.
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular())
            .map_err(|_| ())
            .expect("the compiled-in font is a valid TrueType font");
    });
}

/// Colours for up to eight series, distinguishable in colour-blind vision (Paul Tol's
/// "bright" scheme, then black and grey).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(68, 119, 170),
    RGBColor(238, 102, 119),
    RGBColor(34, 136, 51),
    RGBColor(204, 187, 68),
    RGBColor(102, 204, 238),
    RGBColor(170, 51, 119),
    RGBColor(0, 0, 0),
    RGBColor(128, 128, 128),
];

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// A line through the points.
    Line,
    /// A marker at each point (measurements).
    Markers,
    /// A line with a marker at each point.
    LineMarkers,
}

/// One curve of a line plot.
#[derive(Debug, Clone)]
pub struct Series {
    /// The legend's text.
    pub label: String,
    /// (x, y) points in order of x.
    pub points: Vec<(f64, f64)>,
    /// Line, markers or both.
    pub style: Style,
    /// Index into [`PALETTE`] (taken modulo its length).
    pub colour: usize,
    /// Drawn thin and pale, behind the others (e.g. a raw signal under its average).
    pub faint: bool,
}

/// A line plot: one panel of a figure.
#[derive(Debug, Clone, Default)]
pub struct LinePlot {
    /// Title above the panel.
    pub title: String,
    /// Quantity and unit of the x axis, e.g. "t (s)".
    pub x_label: String,
    /// Quantity and unit of the y axis.
    pub y_label: String,
    /// Logarithmic x axis.
    pub log_x: bool,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// Axis ranges; `None` fits the data (with a margin).
    pub x_range: Option<(f64, f64)>,
    /// Axis ranges; `None` fits the data (with a margin).
    pub y_range: Option<(f64, f64)>,
    /// The curves.
    pub series: Vec<Series>,
}

impl LinePlot {
    /// Whether a point can be drawn on these axes (finite, and positive on a log axis).
    fn drawable(&self, (x, y): (f64, f64)) -> bool {
        x.is_finite() && y.is_finite() && (!self.log_x || x > 0.0) && (!self.log_y || y > 0.0)
    }

    fn finite_points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .filter(|&p| self.drawable(p))
    }

    /// The axis ranges: given, or the data's extent with a margin (a decade's tenth on log axes).
    fn ranges(&self) -> Option<((f64, f64), (f64, f64))> {
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for (x, y) in self.finite_points() {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        if x0 > x1 {
            return None;
        }
        let pad = |lo: f64, hi: f64, log: bool| {
            if log {
                let (a, b) = (lo.log10(), hi.log10());
                let m = ((b - a) * 0.08).max(0.1);
                (10f64.powf(a - m), 10f64.powf(b + m))
            } else {
                let m = ((hi - lo) * 0.05).max(1e-12 * hi.abs().max(1.0));
                (lo - m, hi + m)
            }
        };
        Some((
            self.x_range.unwrap_or_else(|| pad(x0, x1, self.log_x)),
            self.y_range.unwrap_or_else(|| pad(y0, y1, self.log_y)),
        ))
    }
}

/// Draws `panels` side by side in one PNG of `width` × `height` pixels.
///
/// ```
/// use mps::study::plot::{draw_line_plots, LinePlot, Series, Style};
/// let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("line.png");
/// let plot = LinePlot {
///     x_label: "t (s)".into(),
///     y_label: "p (Pa)".into(),
///     series: vec![Series {
///         label: "p = t²".into(),
///         points: (0..50).map(|i| (i as f64, (i * i) as f64)).collect(),
///         style: Style::Line,
///         colour: 0,
///         faint: false,
///     }],
///     ..LinePlot::default()
/// };
/// draw_line_plots(&path, &[plot], 640, 480).unwrap();
/// let png = std::fs::read(&path).unwrap();
/// assert_eq!(&png[1..4], b"PNG");
/// ```
pub fn draw_line_plots(
    path: &Path,
    panels: &[LinePlot],
    width: u32,
    height: u32,
) -> Result<(), PlotError> {
    draw_panels(path, panels, (1, panels.len()), width, height)
}

/// Draws `panels` one above the other in one PNG of `width` × `height` pixels, sharing the
/// width: the form for histories in time, which need it more than height.
///
/// ```
/// use mps::study::plot::{draw_stacked_plots, LinePlot};
/// let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("stacked.png");
/// let plots = vec![LinePlot::default(), LinePlot::default()];
/// draw_stacked_plots(&path, &plots, 800, 480).unwrap(); // two empty panels, each titled so
/// assert!(draw_stacked_plots(&path, &[], 800, 480).is_err());
/// ```
pub fn draw_stacked_plots(
    path: &Path,
    panels: &[LinePlot],
    width: u32,
    height: u32,
) -> Result<(), PlotError> {
    draw_panels(path, panels, (panels.len(), 1), width, height)
}

/// `panels` on a grid of (rows, columns), in reading order.
fn draw_panels(
    path: &Path,
    panels: &[LinePlot],
    grid: (usize, usize),
    width: u32,
    height: u32,
) -> Result<(), PlotError> {
    if panels.is_empty() {
        return Err(PlotError::Empty {
            path: path.into(),
            what: "no panels to draw".into(),
        });
    }
    render(path, width, height, |root| {
        let areas = root.split_evenly(grid);
        for (area, plot) in areas.iter().zip(panels) {
            let Some(((x0, x1), (y0, y1))) = plot.ranges() else {
                area.titled(&format!("{}: no data", plot.title), (FONT, 18))
                    .map_err(|e| e.to_string())?;
                continue;
            };
            match (plot.log_x, plot.log_y) {
                (false, false) => panel(area, plot, x0..x1, y0..y1),
                (true, false) => panel(area, plot, (x0..x1).log_scale(), y0..y1),
                (false, true) => panel(area, plot, x0..x1, (y0..y1).log_scale()),
                (true, true) => panel(area, plot, (x0..x1).log_scale(), (y0..y1).log_scale()),
            }?;
        }
        Ok(())
    })
}

/// How many tick labels an axis of `pixels` has room for, at one per `spacing` pixels: a
/// fixed count crowds a narrow panel's labels into one another.
///
/// ```
/// use mps::study::plot::label_count;
/// assert_eq!(label_count(800, 90), 8);
/// assert_eq!(label_count(120, 90), 2);
/// ```
pub fn label_count(pixels: u32, spacing: u32) -> usize {
    ((pixels / spacing.max(1)) as usize).max(2)
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// One panel on ranges of either kind (linear or logarithmic).
fn panel<X, Y>(area: &Area, plot: &LinePlot, x: X, y: Y) -> Result<(), String>
where
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    // The label areas beside and below the plotting area, the margin around the panel, and
    // the room the caption takes above the plotting area.
    const MARGIN: u32 = 12;
    const X_LABELS: u32 = 44;
    const Y_LABELS: u32 = 64;
    const CAPTION: u32 = 12;
    let (w, h) = area.dim_in_pixel();
    let mut chart = ChartBuilder::on(area)
        .caption(&plot.title, (FONT, 18))
        .margin(MARGIN)
        .x_label_area_size(X_LABELS)
        .y_label_area_size(Y_LABELS)
        .build_cartesian_2d(x, y)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(&plot.x_label)
        .y_desc(&plot.y_label)
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        // Ticks for the plotting area: the panel less its label areas, margins and caption.
        .x_labels(label_count(w.saturating_sub(Y_LABELS + 2 * MARGIN), 70))
        .y_labels(label_count(
            h.saturating_sub(X_LABELS + 2 * MARGIN + CAPTION),
            40,
        ))
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 15))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| e.to_string())?;
    let mut any_label = false;
    for s in &plot.series {
        let c = PALETTE[s.colour % PALETTE.len()];
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|&p| plot.drawable(p))
            .collect();
        let legend = |a: &mut plotters::chart::SeriesAnno<'_, BitMapBackend<'_>>| {
            a.label(s.label.clone())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], c.stroke_width(2)));
        };
        if matches!(s.style, Style::Line | Style::LineMarkers) {
            let style = if s.faint {
                c.mix(0.35).stroke_width(1)
            } else {
                c.stroke_width(2)
            };
            let a = chart
                .draw_series(LineSeries::new(pts.iter().copied(), style))
                .map_err(|e| e.to_string())?;
            if !s.label.is_empty() {
                legend(a);
                any_label = true;
            }
        }
        if matches!(s.style, Style::Markers | Style::LineMarkers) {
            let a = chart
                .draw_series(
                    pts.iter()
                        .map(|&p| Circle::new(p, 4, ShapeStyle::from(c).stroke_width(2))),
                )
                .map_err(|e| e.to_string())?;
            if s.style == Style::Markers && !s.label.is_empty() {
                a.label(s.label.clone())
                    .legend(move |(x, y)| Circle::new((x + 9, y), 4, c.stroke_width(2)));
                any_label = true;
            }
        }
    }
    if any_label {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font((FONT, 13))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .draw()
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// A line of many points (a history of every step) reduced to what `columns` columns of pixels
/// can show: per column its first, lowest, highest and last point, in order of x, so that
/// every spike is still drawn to its full height. Points must be in order of x.
///
/// ```
/// use mps::study::plot::decimate;
/// let pts: Vec<(f64, f64)> = (0..10_000).map(|i| (i as f64, if i == 5_123 { 9.0 } else { 0.0 })).collect();
/// let d = decimate(&pts, 100);
/// assert!(d.len() <= 400);
/// assert!(d.contains(&(5_123.0, 9.0)));
/// assert_eq!(d.first(), pts.first());
/// assert_eq!(d.last(), pts.last());
/// ```
pub fn decimate(points: &[(f64, f64)], columns: usize) -> Vec<(f64, f64)> {
    if points.len() <= 4 * columns.max(1) {
        return points.to_vec();
    }
    let (x0, x1) = (points[0].0, points[points.len() - 1].0);
    let width = (x1 - x0) / columns as f64;
    let mut out = Vec::with_capacity(4 * columns);
    let mut k = 0;
    while k < points.len() {
        let column = (((points[k].0 - x0) / width) as usize).min(columns - 1);
        let mut end = k;
        while end < points.len()
            && (((points[end].0 - x0) / width) as usize).min(columns - 1) == column
        {
            end += 1;
        }
        let run = &points[k..end];
        let lo = run
            .iter()
            .enumerate()
            .min_by(|a, b| a.1 .1.total_cmp(&b.1 .1))
            .map(|p| p.0);
        let hi = run
            .iter()
            .enumerate()
            .max_by(|a, b| a.1 .1.total_cmp(&b.1 .1))
            .map(|p| p.0);
        let mut keep = vec![0, run.len() - 1];
        keep.extend(lo);
        keep.extend(hi);
        keep.sort_unstable();
        keep.dedup();
        out.extend(keep.into_iter().map(|i| run[i]));
        k = end;
    }
    out
}

/// A tick label: no trailing zeros, no round-off digits; powers of ten for the very small.
///
/// ```
/// use mps::study::plot::tick;
/// assert_eq!(tick(10000.0), "10000");
/// assert_eq!(tick(0.15000000000000002), "0.15");
/// assert_eq!(tick(2e-5), "2e-5");
/// assert_eq!(tick(0.0), "0");
/// ```
pub fn tick(v: f64) -> String {
    if v != 0.0 && v.abs() < 1e-3 {
        return format!("{v:.0e}");
    }
    let r = (v * 1e6).round() / 1e6;
    format!("{}", if r == 0.0 { 0.0 } else { r })
}

/// The "jet" colour map (blue, cyan, yellow, red) at `t` in [0, 1], the one MPS papers use for
/// pressure; `t` outside is clamped.
///
/// ```
/// use mps::study::plot::jet;
/// assert_eq!(jet(0.0), (0, 0, 128));
/// assert_eq!(jet(0.5), (128, 255, 128));
/// assert_eq!(jet(1.0), (128, 0, 0));
/// ```
pub fn jet(t: f64) -> (u8, u8, u8) {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let ramp = |x: f64| (1.5 - (4.0 * t - x).abs()).clamp(0.0, 1.0);
    let c = |v: f64| (v * 255.0).round() as u8;
    (c(ramp(3.0)), c(ramp(2.0)), c(ramp(1.0)))
}

/// A particle snapshot: every particle a dot coloured by its value on one fixed scale, with a
/// colour bar; particles without a value (NaN) are grey.
#[derive(Debug, Clone)]
pub struct ParticlePlot<'a> {
    /// Title above the plot.
    pub title: String,
    /// Particle x, m.
    pub x: &'a [f64],
    /// Particle y, m.
    pub y: &'a [f64],
    /// Value of each particle (NaN: drawn grey).
    pub value: &'a [f64],
    /// The colour scale: values at or below `.0` are blue, at or above `.1` red.
    pub range: (f64, f64),
    /// The colour bar's quantity and unit.
    pub bar_label: String,
    /// The region shown, m: ((x0, x1), (y0, y1)).
    pub extent: ((f64, f64), (f64, f64)),
    /// Dot diameter, m (usually l0).
    pub diameter: f64,
}

/// Draws a [`ParticlePlot`] as a PNG of `width` × `height` pixels, at one scale on both axes.
pub fn draw_particles(
    path: &Path,
    plot: &ParticlePlot,
    width: u32,
    height: u32,
) -> Result<(), PlotError> {
    if plot.x.len() != plot.y.len() || plot.x.len() != plot.value.len() {
        return Err(PlotError::Empty {
            path: path.into(),
            what: "positions and values differ in length".into(),
        });
    }
    let ((x0, x1), (y0, y1)) = plot.extent;
    let (lo, hi) = plot.range;
    render(path, width, height, |root| {
        let bar_width = 110u32.min(width / 4);
        let (main, bar) = root.split_horizontally(width.saturating_sub(bar_width));
        let mut chart = ChartBuilder::on(&main)
            .caption(&plot.title, (FONT, 18))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(56)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 15))
            .draw()
            .map_err(|e| e.to_string())?;
        // Dots one spacing across, at the plot's scale (at least two pixels).
        let px = chart.plotting_area().get_pixel_range().0;
        let per_metre = (px.end - px.start) as f64 / (x1 - x0);
        let r = ((0.5 * plot.diameter * per_metre).round() as i32).max(1);
        chart
            .draw_series(
                plot.x
                    .iter()
                    .zip(plot.y)
                    .zip(plot.value)
                    .map(|((&x, &y), &v)| {
                        let c = if v.is_nan() {
                            RGBColor(170, 170, 170)
                        } else {
                            let (r, g, b) = jet((v - lo) / (hi - lo));
                            RGBColor(r, g, b)
                        };
                        Circle::new((x, y), r, c.filled())
                    }),
            )
            .map_err(|e| e.to_string())?;
        colour_bar(&bar, (lo, hi), &plot.bar_label)
    })
}

/// A vertical colour bar over `range`, with ticks and the quantity.
fn colour_bar(area: &Area, (lo, hi): (f64, f64), label: &str) -> Result<(), String> {
    let Range { start: lo, end: hi } = nonempty(lo, hi);
    let mut chart = ChartBuilder::on(area)
        .margin_top(40)
        .margin_bottom(50)
        .margin_right(8)
        .y_label_area_size(0)
        .right_y_label_area_size(58)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(6)
        .y_label_formatter(&|v| tick(*v))
        .label_style((FONT, 12))
        .draw()
        .map_err(|e| e.to_string())?;
    let steps = 200;
    chart
        .draw_series((0..steps).map(|i| {
            let a = lo + (hi - lo) * i as f64 / steps as f64;
            let b = lo + (hi - lo) * (i + 1) as f64 / steps as f64;
            let (r, g, bl) = jet((i as f64 + 0.5) / steps as f64);
            Rectangle::new([(0.0, a), (1.0, b)], RGBColor(r, g, bl).filled())
        }))
        .map_err(|e| e.to_string())?;
    area.draw_text(
        label,
        &TextStyle::from((FONT, 14).into_font()).color(&BLACK),
        (4, 12),
    )
    .map_err(|e| e.to_string())?;
    Ok(())
}

/// Draws with `f` on a white `width` × `height` canvas and writes it as a PNG at `path`.
fn render(
    path: &Path,
    width: u32,
    height: u32,
    f: impl FnOnce(&Area) -> Result<(), String>,
) -> Result<(), PlotError> {
    if width < 64 || height < 64 {
        return Err(PlotError::Empty {
            path: path.into(),
            what: format!("a figure of {width} × {height} pixels is too small (at least 64 × 64)"),
        });
    }
    register_font();
    let draw_err = |message: String| PlotError::Draw {
        path: path.into(),
        message,
    };
    let mut rgb = vec![255u8; width as usize * height as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(e.to_string()))?;
        f(&root).map_err(draw_err)?;
        root.present().map_err(|e| draw_err(e.to_string()))?;
    }
    let png = encode_png(&rgb, width, height).map_err(|e| draw_err(e.to_string()))?;
    write_atomic_bytes(path, &png)?;
    Ok(())
}

/// RGB8 pixels as PNG bytes.
fn encode_png(rgb: &[u8], width: u32, height: u32) -> Result<Vec<u8>, png::EncodingError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        // Figures are mostly flat colour: the best compression makes them several times
        // smaller for little time.
        enc.set_compression(png::Compression::Best);
        enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
        let mut w = enc.write_header()?;
        w.write_image_data(rgb)?;
    }
    Ok(out)
}

/// `lo..hi` with `lo < hi` guaranteed (a degenerate range is widened by 1).
fn nonempty(lo: f64, hi: f64) -> Range<f64> {
    if hi > lo {
        lo..hi
    } else {
        lo - 0.5..lo + 0.5
    }
}
