//! The free surface as a mesh: colour field → marching cubes → POV-Ray / PLY / VTP files.
//!
//! Pipeline, one module per stage:
//! 1. [`field`]: the colour field of the fluid particles on a sparse block grid ([`grid`]);
//! 2. [`marching_cubes`](mod@marching_cubes): its iso-surface as a watertight, outward
//!    oriented [`Mesh`] ([`mesh`]) with the face-consistent case table of [`tables`];
//! 3. writers: [`povray`] (`mesh2` include + scene, and rendering), [`ply`], [`vtp`].
//!
//! ```
//! use mps::surface::{reconstruct, SurfaceParams};
//! // A 6×6×6 lattice block of particles at l0 = 0.01.
//! let l0 = 0.01;
//! let mut p = Vec::new();
//! for k in 0..6 { for j in 0..6 { for i in 0..6 {
//!     p.push([i as f64 * l0, j as f64 * l0, k as f64 * l0]);
//! } } }
//! let mesh = reconstruct(&p, &SurfaceParams::for_l0(l0)).unwrap();
//! assert!(mesh.edge_report().is_closed_oriented());
//! // Edges and corners round off over about a kernel radius: a small block loses ~10 %.
//! assert!((mesh.volume() / (216.0 * l0 * l0 * l0) - 1.0).abs() < 0.15);
//! ```

mod error;
pub mod field;
pub mod frames;
pub mod grid;
pub mod marching_cubes;
pub mod mesh;
pub mod ply;
pub mod povray;
pub mod tables;
pub mod vtp;

pub use error::SurfaceError;
pub use field::colour_field;
pub use frames::{surface_stem, write_frame_surface, FrameSurface};
pub use grid::SparseGrid;
pub use marching_cubes::marching_cubes;
pub use mesh::{EdgeReport, Mesh};
pub use ply::write_ply;
pub use povray::{
    render_povray, render_povray_using, write_povray_mesh, write_povray_scene, SceneSettings,
    UpAxis,
};
pub use vtp::write_vtp;

/// Parameters of the surface reconstruction.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceParams {
    /// Initial particle spacing `l₀` (m): normalises the colour field to 1 inside the fluid.
    pub particle_spacing: f64,
    /// Grid spacing `h` of marching cubes (m) (default `l₀/2`).
    pub spacing: f64,
    /// Kernel support radius `R` (m) (default `2 l₀`).
    pub kernel_radius: f64,
    /// Iso-level of the colour field (default ½). The field is 1 inside a lattice block and falls
    /// to ½ where a flat block's volume `N l₀³` ends (half the kernel support lies in the fluid),
    /// so ½ keeps the enclosed volume equal to the particles' volume; must be > 0.
    pub iso_level: f64,
    /// `Some(T)`: 2D input (all z = 0), the surface of the field extruded over `|z| ≤ T/2` (m).
    pub slab_thickness: Option<f64>,
    /// Cap on the grid's memory (bytes), checked with an estimate before allocating (default
    /// 8 GiB).
    pub memory_limit: u64,
}

impl SurfaceParams {
    /// Defaults for particle spacing `l0`: `h = l0/2`, `R = 2 l0`, iso ½, 3D, 8 GiB cap.
    ///
    /// ```
    /// let p = mps::surface::SurfaceParams::for_l0(0.02);
    /// assert_eq!((p.spacing, p.kernel_radius, p.iso_level), (0.01, 0.04, 0.5));
    /// ```
    pub fn for_l0(l0: f64) -> Self {
        SurfaceParams {
            particle_spacing: l0,
            spacing: 0.5 * l0,
            kernel_radius: 2.0 * l0,
            iso_level: 0.5,
            slab_thickness: None,
            memory_limit: 8 << 30,
        }
    }

    /// The same parameters for 2D input extruded over a slab of `thickness`.
    pub fn with_slab(mut self, thickness: f64) -> Self {
        self.slab_thickness = Some(thickness);
        self
    }
}

/// The free-surface mesh of the fluid particles at `positions`: [`colour_field`] then
/// [`marching_cubes`](fn@marching_cubes) at `params.iso_level`.
pub fn reconstruct(positions: &[[f64; 3]], params: &SurfaceParams) -> Result<Mesh, SurfaceError> {
    let grid = colour_field(positions, params)?;
    marching_cubes(&grid, params.iso_level)
}
