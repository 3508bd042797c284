//! Errors of the surface pipeline (colour field, marching cubes, writers, POV-Ray).

use std::path::PathBuf;

/// Everything that can go wrong while building, writing or rendering a free-surface mesh.
#[derive(Debug, thiserror::Error)]
pub enum SurfaceError {
    /// The particle set is empty (e.g. a frame without fluid particles).
    #[error("no fluid particles: a free surface needs at least one fluid particle")]
    NoParticles,

    /// A numerical parameter is out of its allowed range.
    #[error("invalid surface parameter `{name}` = {value:?}: {allowed}")]
    InvalidParameter {
        /// Parameter name as in [`crate::surface::SurfaceParams`] / [`crate::surface::SceneSettings`].
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },

    /// A particle has a NaN or infinite coordinate.
    #[error("particle {index} has a non-finite position {position:?}")]
    NonFinitePosition {
        /// Index of the particle in the input slice.
        index: usize,
        /// Its position.
        position: [f64; 3],
    },

    /// A particle is so far from the origin that its grid index overflows.
    #[error("particle {index} at {position:?} is too far from the origin for grid spacing {spacing} (|x| / spacing must stay below 1e9)")]
    OutOfRange {
        /// Index of the particle in the input slice.
        index: usize,
        /// Its position.
        position: [f64; 3],
        /// The grid spacing.
        spacing: f64,
    },

    /// Slab extrusion (2D input) was requested but a particle is not in the plane z = 0.
    #[error(
        "particle {index} has z = {z}, but with `slab_thickness` (2D input) every particle must have z = 0"
    )]
    NotPlanar {
        /// Index of the particle in the input slice.
        index: usize,
        /// Its z coordinate.
        z: f64,
    },

    /// Every particle has z = 0 but no slab thickness was given: a 2D run seen as a 3D sheet
    /// one particle thick has no surface at the usual iso-level.
    #[error("all {count} particles have z = 0 (2D input): set `slab_thickness` to extrude the 2D field over a slab")]
    PlanarWithoutSlab {
        /// Number of particles.
        count: usize,
    },

    /// The grid (estimated before allocating) would exceed the memory cap.
    #[error(
        "the surface grid would need about {needed_mib} MiB ({blocks} blocks of {points_per_block} points at spacing {spacing}), more than the memory cap of {limit_mib} MiB; increase `spacing` or `memory_limit`"
    )]
    GridTooLarge {
        /// Estimated bytes needed, in MiB.
        needed_mib: u64,
        /// The cap, in MiB.
        limit_mib: u64,
        /// Number of grid blocks that would be allocated.
        blocks: u64,
        /// Grid points per block.
        points_per_block: u64,
        /// The grid spacing.
        spacing: f64,
    },

    /// The mesh has more vertices than 32-bit triangle indices can address.
    #[error("the mesh would have {vertices} vertices, more than the 2^32 - 1 that 32-bit indices allow; increase `spacing`")]
    TooManyVertices {
        /// Number of vertices.
        vertices: u64,
    },

    /// Writing an output file failed (the atomic writer names the file and the step).
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
    /// Writing an output file failed.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The file being written.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },

    /// The `povray` executable is not installed.
    #[error("`povray` was not found on PATH: install the Debian package `povray` (apt-get install povray)")]
    PovrayMissing,

    /// `povray` ran but failed.
    #[error("povray failed to render {scene} ({status}): {stderr}")]
    PovrayFailed {
        /// The scene file.
        scene: PathBuf,
        /// Exit status.
        status: String,
        /// Last lines of its standard error.
        stderr: String,
    },

    /// Running `povray` failed for another reason (e.g. permissions).
    #[error("cannot run povray on {scene}: {source}")]
    PovrayIo {
        /// The scene file.
        scene: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
}
