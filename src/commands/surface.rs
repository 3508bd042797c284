//! `mps surface DIR` and `mps render DIR`: the free surface of a run's saved frames as meshes
//! and POV-Ray scenes, and their renders.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Context};
use clap::Args;
use mps::case::Case;
use mps::output::{read_vtu, Pvd, PvdEntry, FLUID, PVD_FILE};
use mps::petsc::Petsc;
use mps::surface::{
    reconstruct, render_povray, write_ply, write_povray_mesh, write_povray_scene, write_vtp,
    SceneSettings, SurfaceParams, UpAxis,
};

/// Which frames of a run.
#[derive(Debug, Args)]
pub struct FrameArgs {
    /// The run's output folder (holds particles.pvd and case.toml).
    pub dir: PathBuf,
    /// Frames by simulated time, s (the nearest frame to each), comma-separated.
    #[arg(long, value_delimiter = ',', conflicts_with = "frames")]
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
        args.times
            .iter()
            .map(|&t| {
                (0..entries.len())
                    .min_by(|&a, &b| {
                        (entries[a].time - t)
                            .abs()
                            .total_cmp(&(entries[b].time - t).abs())
                    })
                    .expect("not empty")
            })
            .collect()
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

fn stem(index: usize) -> String {
    format!("surface_{index:05}")
}

/// The tank's inner box, for the scene (z over the slab in 2D).
fn tank_box(case: &Case, slab: f64) -> ([f64; 3], [f64; 3]) {
    let t = &case.geometry.tank;
    if case.dimension == 2 {
        ([0.0, 0.0, -0.5 * slab], [t[0], t[1], 0.5 * slab])
    } else {
        ([0.0; 3], [t[0], t[1], t[2]])
    }
}

pub fn surface(petsc: &Petsc, args: &SurfaceArgs) -> anyhow::Result<ExitCode> {
    let (case, chosen) = frames(&args.frames)?;
    let l0 = case.numerics.l0;
    let slab = args.slab * l0;
    let mut params = SurfaceParams::for_l0(l0);
    params.spacing = args.spacing * l0;
    params.kernel_radius = args.kernel_radius * l0;
    if case.dimension == 2 {
        params = params.with_slab(slab);
    }
    let out = surface_dir(&args.frames.dir);
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let (lo, hi) = tank_box(&case, slab);
    let mut text = String::new();
    for (index, entry) in chosen {
        let path = args.frames.dir.join(&entry.file);
        let frame = read_vtu(&path)?;
        let fluid: Vec<[f64; 3]> = frame
            .positions
            .iter()
            .zip(&frame.particle_type)
            .filter(|(_, &t)| t == FLUID)
            .map(|(p, _)| *p)
            .collect();
        if fluid.is_empty() {
            bail!("{}: the frame has no fluid particles", path.display());
        }
        let mesh = reconstruct(&fluid, &params)
            .with_context(|| format!("the surface of {}", path.display()))?;
        let s = stem(index);
        write_povray_mesh(&mesh, &out.join(format!("{s}.inc")), UpAxis::Y)?;
        let scene = SceneSettings::for_tank(lo, hi, UpAxis::Y, args.width, args.height);
        write_povray_scene(&out.join(format!("{s}.pov")), &format!("{s}.inc"), &scene)?;
        write_ply(&mesh, &out.join(format!("{s}.ply")))?;
        write_vtp(&mesh, &out.join(format!("{s}.vtp")))?;
        text += &format!(
            "{s}: t = {:.4} s, {} fluid particles, {} triangles, volume {:.4e} m³\n",
            entry.time,
            fluid.len(),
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
        let s = stem(index);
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
