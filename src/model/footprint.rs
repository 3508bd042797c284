//! What a run of a case holds in memory at its peak, estimated from the particle counts and the
//! data structures a step fills, so that a case too large for the machine is refused before
//! anything is allocated.
//!
//! Each term below is one structure: its entries per particle times their size. The neighbour
//! lists and the PPE matrix dominate; their entries are the lattice points within a radius,
//! π r² (2D) or 4/3 π r³ (3D) in units of l0. The preconditioner is chosen at run time through
//! PETSc's options, so it is allowed twice the matrix: BoomerAMG's hierarchy needs about that,
//! ICC(0) about half. The total is compared with peak resident sizes measured in
//! `docs/performance.md`.

use crate::case::Case;
use crate::model::geometry::{self, Counts};

/// Bytes of an `f64`, of a `u32` index or an `i32` column index.
const F64: f64 = 8.0;
const INDEX: f64 = 4.0;

/// The process before any particle: the program and its libraries (PETSc, MPI), about what
/// `mps check` of a small case holds.
const PROCESS: f64 = 40e6;

/// The memory a run of `case` with `counts` particles needs at its peak, in bytes.
///
/// ```
/// use mps::{case::Case, model::{footprint, geometry}};
/// let case = Case::from_file("cases/dam_break_3d.toml".as_ref()).unwrap();
/// let bytes = footprint::peak_bytes(&case, &geometry::count(&case).unwrap());
/// let per_particle = bytes / 73_648.0;
/// assert!(per_particle > 1500.0 && per_particle < 3000.0, "{per_particle}");
/// ```
pub fn peak_bytes(case: &Case, counts: &Counts) -> f64 {
    let d = case.dimension as f64;
    let n = &case.numerics;
    let r = &n.radius;
    let ball = |radius: f64| {
        if case.dimension == 2 {
            std::f64::consts::PI * radius.powi(2)
        } else {
            4.0 / 3.0 * std::f64::consts::PI * radius.powi(3)
        }
    };
    let (fluid, unknowns, all) = (
        counts.fluid as f64,
        counts.pressure_rows() as f64,
        counts.total() as f64,
    );
    let vector = F64 * d;

    // Every particle: its state (position, velocity, pressure, kind, id, number density, free
    // surface), the step's copies (u*, r*, n^k, n*, p, flags) and the search grid's sorted index
    // and positions.
    let state = 2.0 * vector + 2.0 * F64 + 1.0 + INDEX + 1.0;
    let step = 2.0 * vector + 3.0 * F64 + 1.0;
    let grid = INDEX + vector;
    let per_particle = state + step + grid;

    // The search grid's cells, half the search radius wide, over the lattice's box (twice: the
    // starts and their fill counters).
    let search = (r.max() + n.neighbour_skin) * n.l0;
    let grid_cells = 2.0 * INDEX * geometry::grid_cells(case, 0.5 * search);

    // The neighbour lists (u32 indices, with the eighth more that they reserve): fluid and
    // wall particles at the pressure operators' radius (with its skin), with a pair weight
    // per distinct pressure kernel. The viscous term's neighbours are found in the grid as it
    // goes, and never stored.
    let slack = 1.125;
    let pressure = r
        .number_density
        .max(r.laplacian)
        .max(r.gradient)
        .max(n.collision.distance)
        + n.neighbour_skin;
    let mut kernels = vec![r.number_density, r.laplacian, r.gradient];
    kernels.sort_by(f64::total_cmp);
    kernels.dedup();
    let short = unknowns * ball(pressure);
    let lists = INDEX * slack * short + F64 * kernels.len() as f64 * short;

    // The PPE: one row per unknown, a column index and a value per neighbour within the
    // Laplacian's radius and the diagonal (PETSc shares the arrays), the preconditioner, the
    // right-hand side, the solution and the Krylov vectors.
    let matrix = unknowns * (ball(r.laplacian) + 1.0) * (INDEX + F64);
    let ppe = 3.0 * matrix + unknowns * 8.0 * F64;

    // A particle file being written: the arrays of the fluid particles (position, velocity,
    // pressure, number density, type, surface flag, id), compressed and base64-encoded.
    let output = fluid * (2.0 * 3.0 * F64 + 2.0 * F64 + 2.0 * INDEX + F64) * 2.5;

    PROCESS + all * per_particle + grid_cells + lists + ppe + output
}
