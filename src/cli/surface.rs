//! `mps surface DIR` and `mps render DIR`: the free surface of a run's saved frames as meshes
//! and POV-Ray scenes, and their renders.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Context};
use clap::Args;
use mps::case::Case;
use mps::output::{read_frame, Pvd, PvdEntry, FLUID, PVD_FILE};
use mps::petsc::Petsc;
use mps::surface::{render_povray, surface_stem, write_frame_surface, FrameSurface};

/// Which frames of a run.
#[derive(Debug, Args)]
pub struct FrameArgs {
    /// The run's output folder (holds particles.pvd and case.toml).
    pub dir: PathBuf,
    /// Frames by simulated time, s (the nearest frame to each), comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        conflicts_with = "frames",
        allow_negative_numbers = true
    )]
    pub times: Vec<f64>,
    /// Frames by index in particles.pvd, comma-separated (default: all).
    #[arg(long, value_delimiter = ',')]
    pub frames: Vec<usize>,
}

/// Arguments of `mps surface`.
#[derive(Debug, Args)]
pub struct SurfaceArgs {
    #[command(flatten)]
    pub frames: FrameArgs,
    /// Grid spacing of marching cubes, in units of l0.
    #[arg(long, default_value_t = 0.5)]
    pub spacing: f64,
    /// Radius of the colour field's kernel, in units of l0.
    #[arg(long, default_value_t = 2.0)]
    pub kernel_radius: f64,
    /// Thickness of the slab a 2D run is extruded over, in units of l0.
    #[arg(long, default_value_t = 8.0)]
    pub slab: f64,
    /// Image size the scenes are set up for.
    #[arg(long, default_value_t = 800)]
    pub width: u32,
    /// Image size the scenes are set up for.
    #[arg(long, default_value_t = 600)]
    pub height: u32,
}

/// Arguments of `mps render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    #[command(flatten)]
    pub frames: FrameArgs,
    /// Image width, pixels.
    #[arg(long, default_value_t = 800)]
    pub width: u32,
    /// Image height, pixels.
    #[arg(long, default_value_t = 600)]
    pub height: u32,
}

/// The run's resolved case and the frames chosen.
fn frames(args: &FrameArgs) -> anyhow::Result<(Case, Vec<(usize, PvdEntry)>)> {
    let case = Case::from_file(&args.dir.join("case.toml"))
        .with_context(|| format!("{} is not an mps run folder", args.dir.display()))?;
    let pvd = Pvd::read(&args.dir.join(PVD_FILE))?;
    let entries = pvd.entries();
    if entries.is_empty() {
        bail!("{}: the run has no frames", args.dir.display());
    }
    let mut chosen: Vec<usize> = if !args.times.is_empty() {
        let (first, last) = (entries[0].time, entries[entries.len() - 1].time);
        // Half the mean spacing of the frames beyond either end still picks the end frame.
        let slack = if entries.len() > 1 {
            0.5 * (last - first) / (entries.len() - 1) as f64
        } else {
            f64::INFINITY
        };
        args.times
            .iter()
            .map(|&t| {
                if !t.is_finite() {
                    bail!("--times {t}: not a time");
                }
                if t < first - slack || t > last + slack {
                    bail!(
                        "--times {t}: the run has frames from t = {first} s to {last} s ({})",
                        args.dir.display()
                    );
                }
                pvd.nearest(t)
                    .ok_or_else(|| anyhow::anyhow!("{}: the run has no frames", args.dir.display()))
            })
            .collect::<anyhow::Result<_>>()?
    } else if !args.frames.is_empty() {
        for &f in &args.frames {
            if f >= entries.len() {
                bail!(
                    "--frames {f}: the run has frames 0 to {}",
                    entries.len() - 1
                );
            }
        }
        args.frames.clone()
    } else {
        (0..entries.len()).collect()
    };
    chosen.dedup();
    Ok((
        case,
        chosen
            .into_iter()
            .map(|i| (i, entries[i].clone()))
            .collect(),
    ))
}

fn surface_dir(run: &Path) -> PathBuf {
    run.join("surface")
}

pub fn surface(petsc: &Petsc, args: &SurfaceArgs) -> anyhow::Result<ExitCode> {
    let (case, chosen) = frames(&args.frames)?;
    let opts = FrameSurface {
        spacing: args.spacing,
        kernel_radius: args.kernel_radius,
        slab: args.slab,
        width: args.width,
        height: args.height,
    };
    let out = surface_dir(&args.frames.dir);
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let mut text = String::new();
    for (index, entry) in chosen {
        let path = args.frames.dir.join(&entry.file);
        let frame = read_frame(&path)?;
        if !frame.particle_type.contains(&FLUID) {
            bail!("{}: the frame has no fluid particles", path.display());
        }
        let mesh = write_frame_surface(&case, &frame, &opts, &out, index)
            .with_context(|| format!("the surface of {}", path.display()))?;
        text += &format!(
            "{}: t = {:.4} s, {} triangles, volume {:.4e} m³\n",
            surface_stem(index),
            entry.time,
            mesh.triangles.len(),
            mesh.volume()
        );
    }
    text += &format!("meshes and scenes in {}\n", out.display());
    super::print(petsc, &text)?;
    Ok(ExitCode::SUCCESS)
}

pub fn render(petsc: &Petsc, args: &RenderArgs) -> anyhow::Result<ExitCode> {
    let (_, chosen) = frames(&args.frames)?;
    let out = surface_dir(&args.frames.dir);
    let mut text = String::new();
    for (index, entry) in chosen {
        let s = surface_stem(index);
        let scene = out.join(format!("{s}.pov"));
        if !scene.exists() {
            bail!(
                "{}: no scene for frame {index} (t = {:.4} s): run `mps surface {}` first",
                scene.display(),
                entry.time,
                args.frames.dir.display()
            );
        }
        let png = out.join(format!("{s}.png"));
        render_povray(&scene, &png, args.width, args.height)?;
        text += &format!("{}\n", png.display());
    }
    super::print(petsc, &text)?;
    Ok(ExitCode::SUCCESS)
}
